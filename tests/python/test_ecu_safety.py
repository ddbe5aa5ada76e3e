"""Safety rules of the ECU application, opendbc style: per rule a case that must pass and one that must be rejected.

Over the C application itself (firmware/src/frac_app.c through the SIL export, :mod:`ecu_rig`). The rule
names are the ``rule`` marks; tests/mutation/mutants.py lists for each rule a mutation of the C code (a check
deleted, a comparison flipped, a constant +-1) that must make at least one test of the rule fail, and
tests/python/test_safety_mutation.py (a sample) / tests/mutation/run_mutants.py (all) prove it. The limits come
from the library (``InProcessEcu.constants``), so the tests follow the one definition.
"""

from __future__ import annotations

import dataclasses
import itertools

import pytest
from ecu_rig import EcuRig, moving, moving_set, reseal, sensor_frame
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from frac import can_contract as cc
from frac.calibration import load_calibration
from frac.secoc import DEVELOPMENT_KEY
from frac.sil.ecu import InProcessEcu, message_from_wire
from frac.sil.params import make_params

pytestmark = pytest.mark.firmware

LIMITS = InProcessEcu().constants
RAMP = LIMITS["FRAC_OUTPUT_RAMP_N"]
SLEW = LIMITS["FRAC_OUTPUT_SLEW_N"]
STEP_D = LIMITS["FRAC_APP_PLAUS_STEP_DEFLECTION"]
STEP_R = LIMITS["FRAC_APP_PLAUS_STEP_RATE"]
STEP_V = LIMITS["FRAC_APP_PLAUS_STEP_VELOCITY"]
TOL = LIMITS["FRAC_APP_PLAUS_RATE_TOLERANCE"]
MIN_GAP_US = 1000 * LIMITS["FRAC_APP_MIN_GAP_NUM"] // LIMITS["FRAC_APP_MIN_GAP_DEN"]
TESTER_GAP_US = 1000 * LIMITS["FRAC_CAN_TESTER_CMD_MIN_GAP_MS"] * LIMITS["FRAC_APP_MIN_GAP_NUM"] // LIMITS[
    "FRAC_APP_MIN_GAP_DEN"]  # fmt: skip
REST = ((0, 0, 0),) * 4


def rule(name: str) -> pytest.MarkDecorator:
    return pytest.mark.rule(name)


def warmed_up(periods: int = 20) -> EcuRig:
    rig = EcuRig()
    for _ in range(periods):
        rig.period(moving_set(rig.k))
    return rig


# ---------------------------------------------------------------------------- own time base


@rule("tick_only")
def test_tick_runs_exactly_one_step() -> None:
    rig = warmed_up()
    assert rig.counter("ticks") == 20 and sum(m.arbitration_id == 0x100 for m in rig.tx) == 20


@rule("tick_only")
def test_frames_never_run_a_step_even_1000_in_1_ms() -> None:
    rig = warmed_up()
    for n in range(1000):
        rig.feed(sensor_frame(0, (rig.counters[0] + n) % 16, *moving(rig.k)), offset_us=n)
    assert rig.ecu.pop_tx() == [], "1000 valid FL frames in 1 ms gave 1000 ActuatorCmds before issue 10"


@rule("timeout")
def test_a_sample_exactly_the_timeout_old_is_used() -> None:
    rig = warmed_up()
    rig.sensor(0, *moving(rig.k), offset_us=0)  # 3 ms before the tick that closes period k+2
    for _ in range(3):
        f = rig.period((None, *moving_set(rig.k)[1:]))
    assert rig.ecu.corner_states()[0] == "OK" and f[0] != 0 and rig.counter("held_samples") == 2


@rule("timeout")
def test_a_sample_older_than_the_timeout_is_not_used() -> None:
    rig = warmed_up()
    rig.sensor(0, *moving(rig.k), offset_us=-1)  # 3.001 ms before that tick
    for _ in range(3):
        rig.period((None, *moving_set(rig.k)[1:]))
    assert rig.ecu.corner_states()[0] == "FAULT" and rig.ecu.corner_reasons()[0] == "TIMEOUT"


@rule("no_time_shift")
def test_one_bad_frame_shifts_no_other_corner() -> None:
    clean, faulty = warmed_up(), warmed_up()
    for _ in range(40):
        k = clean.k
        fc = clean.period(moving_set(k))
        if k == 25:  # FL's frame corrupted in one period
            faulty.feed(sensor_frame(0, faulty.counters[0], *moving(k), seal=False), 100)
            faulty.counters[0] += 1
            ff = faulty.period((None, *moving_set(k)[1:]))
        else:
            ff = faulty.period(moving_set(k))
        assert ff[1:] == fc[1:], f"period {k}: FR/RL/RR must not move in time"
        assert faulty.ecu.corner_states()[0] == "OK", "FL bridged the bad frame with its held sample"
    assert faulty.counter("bad_crc") == 1 and faulty.counter("held_samples") == 1


# ---------------------------------------------------------------------------- rate supervision


@rule("min_gap")
def test_frames_0_6_periods_apart_are_accepted() -> None:
    rig = EcuRig()
    rig.feed(sensor_frame(0, 0, 0), 0)
    rig.feed(sensor_frame(0, 1, 0), MIN_GAP_US)
    assert rig.counter("rx_accepted") == 2 and rig.counter("too_fast") == 0


@rule("min_gap")
def test_frames_closer_than_0_6_periods_are_rejected_and_neither_is_used() -> None:
    attacked, silent = warmed_up(), warmed_up()
    k = attacked.k
    attacked.sensor(0, *moving(k), offset_us=100)
    forged = sensor_frame(0, attacked.counters[0], *moving(k))  # a second sender's frame, plausible
    attacked.feed(forged, 100 + MIN_GAP_US - 1)
    got = attacked.period((None, *moving_set(k)[1:]))
    held = silent.period((None, *moving_set(k)[1:]))  # FL without a frame: its previous sample
    assert attacked.counter("too_fast") == 1 and attacked.counter("suspect_samples") == 1
    assert got == held, "neither frame of the pair reached the law"


@rule("rate_degrade")
def test_a_single_rate_violation_does_not_degrade_the_corner() -> None:
    rig = warmed_up()
    rig.sensor(0, *moving(rig.k))
    rig.feed(sensor_frame(0, rig.counters[0], *moving(rig.k)), 110)
    rig.period((None, *moving_set(rig.k)[1:]))
    for _ in range(20):
        rig.period(moving_set(rig.k))
    assert rig.ecu.corner_states()[0] == "OK" and rig.counter("corner_faults") == 0


@rule("rate_degrade")
def test_a_4x_rate_stream_degrades_only_its_corner() -> None:
    rig = warmed_up()
    for _ in range(5):
        for c in (1, 2, 3):
            rig.sensor(c, *moving(rig.k, c))
        for n in range(4):
            rig.sensor(0, *moving(rig.k), offset_us=300 + 200 * n)
        rig.tick()
    assert rig.ecu.corner_states() == ("FAULT", "OK", "OK", "OK"), "4x rate on FL faulted FR/RL/RR before issue 10"
    assert rig.ecu.corner_reasons()[0] == "TOO_FAST"


# ---------------------------------------------------------------------------- masquerade, reserved bits, E2E


@rule("masquerade")
def test_frames_on_other_ids_are_no_masquerade() -> None:
    rig = warmed_up()
    rig.feed(message_from_wire(0x123, 0x03, bytes(8)), 50)
    rig.feed(message_from_wire(0x7F0, 0x03, bytes(8)), 60)
    st_ = rig.run_to_status(moving_set(rig.k))
    assert rig.counter("masquerade") == 0 and not st_.masquerade


@rule("masquerade")
@pytest.mark.parametrize("own_id", [0x100, 0x300, 0x301, 0x302])
def test_a_frame_on_an_own_transmit_id_is_counted_and_flagged(own_id: int) -> None:
    rig = warmed_up()
    rig.feed(message_from_wire(own_id, 0x03, bytes(16 if own_id == 0x300 else 8)), 50)
    st_ = rig.run_to_status(moving_set(rig.k))
    assert rig.counter("masquerade") == 1 and st_.masquerade


@rule("reserved_bits")
def test_reserved_bits_zero_are_accepted() -> None:
    rig = EcuRig()
    rig.sensor(0, 100, reserved=0)
    assert rig.counter("rx_accepted") == 1


@rule("reserved_bits")
@pytest.mark.parametrize("bits", [1, 2, 4])
def test_any_reserved_bit_set_is_rejected(bits: int) -> None:
    rig = EcuRig()
    rig.sensor(0, 100, reserved=bits)
    assert rig.counter("reserved_bits") == 1 and rig.counter("rx_accepted") == 0


@rule("e2e")
@pytest.mark.parametrize("advance", [1, 2, 3])
def test_counter_advances_up_to_3_are_accepted(advance: int) -> None:
    rig = EcuRig()
    rig.feed(sensor_frame(0, 0, 100), 0)
    rig.feed(sensor_frame(0, advance, 100), 1000)
    assert rig.counter("rx_accepted") == 2 and rig.counter("lost_frames") == advance - 1


@rule("e2e")
@pytest.mark.parametrize(("advance", "counter"), [(0, "counter_repeated"), (4, "counter_jump"), (None, "bad_crc")])
def test_repeated_jumping_or_corrupt_frames_are_rejected(advance: int | None, counter: str) -> None:
    rig = EcuRig()
    rig.feed(sensor_frame(0, 0, 100), 0)
    bad = sensor_frame(0, 1, 100, seal=False) if advance is None else sensor_frame(0, advance, 100)
    rig.feed(bad, 1000)
    assert rig.counter(counter) == 1 and rig.counter("rx_accepted") == 1


@rule("e2e_status")
def test_e2e_status_is_valid_for_a_clean_stream() -> None:
    rig = warmed_up()
    assert rig.run_to_status(moving_set(rig.k)).e2e_status == ("VALID",) * 4


@rule("e2e_status")
def test_e2e_status_reports_each_failure_per_corner() -> None:
    rig = warmed_up(30)
    k = rig.k
    rig.feed(sensor_frame(0, (rig.counters[0] - 1) % 16, *moving(k)), 100)  # FL repeated
    rig.feed(sensor_frame(2, rig.counters[2], *moving(k, 2), seal=False), 200)  # RL corrupt
    rig.feed(sensor_frame(3, (rig.counters[3] + 7) % 16, *moving(k, 3)), 250)  # RR jump
    rig.counters[2] += 1
    rig.tick()  # FR: nothing this period
    st_ = rig.run_to_status(moving_set(rig.k))
    assert st_.e2e_status == ("REPEATED", "NO_NEW_DATA", "ERROR", "WRONG_SEQUENCE")


@rule("bucket")
def test_one_bad_frame_in_three_never_faults() -> None:
    rig = warmed_up()
    for n in range(60):
        s = moving_set(rig.k)
        if n % 3 == 2:
            rig.feed(sensor_frame(0, rig.counters[0], *s[0], seal=False), 100)
            rig.counters[0] += 1
            rig.period((None, *s[1:]))
        else:
            rig.period(s)
    assert rig.counter("corner_faults") == 0 and rig.counter("bad_crc") == 20


@rule("bucket")
def test_four_bad_frames_in_a_row_fault_the_corner_even_between_good_timing() -> None:
    rig = EcuRig()
    rig.feed(sensor_frame(0, 0, 0), 0)
    for n in range(1, 5):  # 1 ms apart, never a timeout: the bucket (2, 4, 6, 8) faults it
        rig.feed(sensor_frame(0, n, 0, seal=False), 1000 * n)
    assert rig.ecu.corner_states()[0] == "FAULT" and rig.ecu.corner_reasons()[0] == "BAD_FRAMES"


@rule("recovery")
def test_ten_good_frames_recover_a_faulted_corner() -> None:
    rig = warmed_up()
    rig.sensor(0, 0, fault=True)
    rig.period((None, *moving_set(rig.k)[1:]))
    for n in range(10):
        rig.period(moving_set(rig.k))
        assert rig.ecu.corner_states()[0] == ("OK" if n == 9 else "FAULT")
    assert rig.counter("corner_recoveries") == 1


@rule("recovery")
def test_nine_good_frames_and_a_bad_one_do_not_recover() -> None:
    rig = warmed_up()
    rig.sensor(0, 0, fault=True)
    rig.period((None, *moving_set(rig.k)[1:]))
    for n in range(12):
        s = moving_set(rig.k)
        if n == 9:
            rig.feed(sensor_frame(0, rig.counters[0], *s[0], seal=False), 100)
            rig.counters[0] += 1
            rig.period((None, *s[1:]))
        else:
            rig.period(s)
    assert rig.ecu.corner_states()[0] == "FAULT" and rig.counter("corner_recoveries") == 0


@rule("content")
def test_declared_range_edges_are_in_range() -> None:
    rig = EcuRig()
    rig.sensor(0, 32000, 25000, -25000)
    assert rig.counter("rx_accepted") == 1


@rule("content")
@pytest.mark.parametrize(("values", "fault", "why"), [((32001, 0, 0), False, "OUT_OF_RANGE"),
                                                      ((0, 0, -25001), False, "OUT_OF_RANGE"),
                                                      ((0, 0, 0), True, "SENSOR_FAULT")])  # fmt: skip
def test_out_of_range_or_a_sensor_fault_faults_the_corner_at_once(values: tuple[int, int, int], fault: bool,
                                                                  why: str) -> None:  # fmt: skip
    rig = EcuRig()
    rig.sensor(0, *values, fault=fault)
    assert rig.ecu.corner_states()[0] == "FAULT" and rig.ecu.corner_reasons()[0] == why


# ---------------------------------------------------------------------------- plausibility


def second_sample(first: tuple[int, int, int], second: tuple[int, int, int], gap: int = 1) -> EcuRig:
    rig = EcuRig()
    rig.feed(sensor_frame(0, 0, *first), 0)
    rig.feed(sensor_frame(0, gap, *second), 1000 * gap)
    return rig


@rule("plausible_step")
@pytest.mark.parametrize(("first", "second"), [
    ((0, 0, 0), (0, 0, STEP_V)), ((0, 0, 0), (0, 0, -STEP_V)),  # body-side acceleration at its limit
    ((0, 0, 0), (50, STEP_R, 0)),  # deflection-rate step at its limit, deflection consistent
    ((0, 25000, 0), (725, 25000, 0)),  # the fastest consistent deflection change at the 2.5 m/s range
])  # fmt: skip
def test_changes_at_the_physical_limits_are_accepted(first: tuple[int, int, int], second: tuple[int, int, int]) -> None:
    assert second_sample(first, second).counter("rx_accepted") == 2


@rule("plausible_step")
@pytest.mark.parametrize("second", [(STEP_D + 1, 0, 0), (0, STEP_R + 1, 0), (0, 0, -STEP_V - 1)])
def test_changes_beyond_the_physical_limits_are_rejected(second: tuple[int, int, int]) -> None:
    rig = second_sample((0, 0, 0), second)
    assert rig.counter("implausible_step") == 1 and rig.counter("rx_accepted") == 1


@rule("plausible_step")
def test_the_limits_scale_with_lost_frames() -> None:
    assert second_sample((0, 0, 0), (0, 0, 3 * STEP_V), gap=3).counter("rx_accepted") == 2
    assert second_sample((0, 0, 0), (0, 0, 3 * STEP_V + 1), gap=3).counter("implausible_step") == 1


# rate 1 m/s over 1 ms predicts (10000 + 10000) / 100 = 200 LSB of deflection; tolerance TOL + 200 / 4 = 150
@rule("plausible_rate")
@pytest.mark.parametrize(("rate", "d"), [(0, TOL), (0, -TOL), (10000, 200 + TOL + 50), (10000, 200 - TOL - 50)])
def test_deflection_changes_consistent_with_the_rate_are_accepted(rate: int, d: int) -> None:
    assert second_sample((0, rate, 0), (d, rate, 0)).counter("rx_accepted") == 2


@rule("plausible_rate")
@pytest.mark.parametrize(("rate", "d"), [(0, TOL + 1), (0, -TOL - 1), (10000, 351), (10000, 49)])
def test_deflection_changes_contradicting_the_rate_are_rejected(rate: int, d: int) -> None:
    rig = second_sample((0, rate, 0), (d, rate, 0))
    assert rig.counter("implausible_rate") == 1 and rig.counter("rx_accepted") == 1


@rule("plausible_rate")
def test_alternating_0_16_m_every_1_ms_gives_no_chatter() -> None:
    rig = warmed_up(30)
    forces = []
    for n in range(60):
        s = list(moving_set(rig.k))
        s[0] = (32000 if n % 2 else -32000, 0, 0)
        forces.append(rig.period(s)[0])
        if n == 2:  # no usable sample for the timeout: degraded, and the reason is why the frames were refused
            assert rig.ecu.corner_states()[0] == "FAULT" and rig.ecu.corner_reasons()[0] == "IMPLAUSIBLE"
    steps = [abs(b - a) for a, b in itertools.pairwise(forces)]
    assert max(steps) <= RAMP and forces[-1] == 0, "+-2 kN at 500 Hz before issue 10"
    assert rig.ecu.corner_reasons()[0] == "IMPLAUSIBLE"


@rule("stuck")
def test_corners_all_at_rest_are_not_stuck() -> None:
    rig = EcuRig()
    for _ in range(300):
        rig.period(REST)
    assert rig.counter("stuck") == 0 and rig.ecu.corner_states() == ("OK",) * 4


@rule("stuck")
def test_a_sensor_frozen_while_another_corner_moves_is_stuck_after_25_steps() -> None:
    rig = EcuRig()
    for _ in range(10):
        rig.period(REST)
    for n in range(LIMITS["FRAC_APP_STUCK_STEPS"] + 5):
        rig.period(((40 * (n + 1), 2000, 0), (0, 0, 0), None, None))  # FL moves, FR frozen (RL, RR silent)
        if n + 1 < LIMITS["FRAC_APP_STUCK_STEPS"]:
            assert rig.counter("stuck") == 0
    assert rig.counter("stuck") == 1 and rig.ecu.corner_reasons()[1] == "STUCK"


# ---------------------------------------------------------------------------- output stage


def stiff_rig() -> EcuRig:
    """An ECU whose constant-gains mode has K_D = 30 kN s/m: the law can ask for a full-scale step."""
    cal = load_calibration()
    cal = dataclasses.replace(cal, frac=dataclasses.replace(cal.frac, constant_kd_n_s_per_m=30000.0))
    rig = EcuRig(params=make_params(cal))
    rig.feed(rig.tester(cc.Mode.FRAC_CONSTANT_GAINS), 0)
    for _ in range(30):
        rig.period(REST)
    return rig


@rule("slew")
def test_the_laws_small_changes_pass_unlimited() -> None:
    rig = stiff_rig()
    before = rig.period(REST)[0]
    after = rig.period(((0, 0, 100), *REST[1:]))[0]  # the upper end at 0.01 m/s
    assert 0 < abs(after - before) < SLEW and rig.counter("slew_limited") == 0


def rising(n: int) -> tuple[int, int, int]:
    """FL's upper end accelerating upwards at the plausible limit (0.1 m/s per ms), n periods after the start."""
    return 0, 0, min(25000, STEP_V * (n + 1))


@rule("slew")
def test_a_step_the_law_asks_for_is_slew_limited() -> None:
    rig = stiff_rig()
    rig.period(REST)
    forces = [rig.period((rising(n), *REST[1:]))[0] for n in range(5)]  # the law asks for -4000 N at once
    assert forces[:4] == [-SLEW, -2 * SLEW, -3 * SLEW, -4000] and rig.counter("slew_limited") == 3


@rule("ramp")
def test_a_fault_ramps_the_force_to_0_n_in_20_steps_at_most() -> None:
    rig = stiff_rig()
    for n in range(6):
        f = rig.period((rising(n), *REST[1:]))
    rig.sensor(0, 0, fault=True)
    forces = [f[0]] + [rig.period((None, *REST[1:]))[0] for _ in range(25)]
    steps = [b - a for a, b in itertools.pairwise(forces)]
    assert forces[0] == -4000 and all(0 <= s <= RAMP for s in steps) and forces[20] == 0
    assert sum(1 for s in steps if s) == 4000 // RAMP, "4000 N -> 0 N stepped in one period before issue 10"


@rule("ramp")
def test_a_recovered_corner_ramps_back_up() -> None:
    rig = stiff_rig()
    rig.sensor(0, 0, fault=True)
    rig.period((None, *REST[1:]))
    forces = [rig.period((rising(n), *REST[1:]))[0] for n in range(15)]
    assert forces[:9] == [0] * 9 and forces[9:13] == [-RAMP, -2 * RAMP, -3 * RAMP, -4 * RAMP]


@rule("mode_ramp")
def test_passive_ramps_to_0_n_and_shows_why() -> None:
    rig = warmed_up(40)
    before = rig.period(moving_set(rig.k))
    rig.feed(rig.tester(cc.Mode.PASSIVE), 50)  # before the period's sensor frames
    forces = [before] + [rig.period(moving_set(rig.k)) for _ in range(20)]
    for j in range(4):
        steps = [abs(b[j] - a[j]) for a, b in itertools.pairwise(forces)]
        assert max(steps) <= RAMP and forces[-1][j] == 0
    first = cc.decode_ecu_status(bytes(next(m for m in rig.tx if m.arbitration_id == 0x300 and
                                            cc.decode_ecu_status(bytes(m.data)).cycle_counter > 41).data))
    assert first.mode == cc.Mode.PASSIVE and first.mode_reason == "TESTER_CMD" and any(first.ramp)
    assert first.tester_verdict == "ACCEPTED"


# ---------------------------------------------------------------------------- authenticated commands


@rule("secoc_mac")
def test_a_command_authenticated_with_the_key_is_applied() -> None:
    rig = warmed_up()
    rig.feed(rig.tester(cc.Mode.PASSIVE))
    assert rig.ecu.mode == 0 and rig.counter("tester_commands") == 1


@rule("secoc_mac")
@pytest.mark.parametrize("forgery", ["other_key", "flipped_mac_bit", "flipped_payload_bit"])
def test_a_forged_command_is_refused(forgery: str) -> None:
    rig = warmed_up()
    msg = rig.tester(cc.Mode.PASSIVE, key=bytes(16) if forgery == "other_key" else None)
    data = bytearray(msg.data)
    if forgery == "flipped_mac_bit":
        data[15] ^= 0x01
    elif forgery == "flipped_payload_bit":
        data[1] ^= 0x40  # ResetAdaptation: a different command under the same MAC
    rig.feed(reseal(msg, data))
    assert rig.ecu.mode == 2 and rig.counter("tester_bad_mac") == 1, "a forged PASSIVE was applied before issue 10"


@rule("secoc_freshness")
def test_a_newer_freshness_is_applied() -> None:
    rig = warmed_up()
    rig.feed(rig.tester(cc.Mode.PASSIVE), 0)
    rig.k += 20
    rig.feed(rig.tester(cc.Mode.FRAC_FUZZY), 0)
    assert rig.ecu.mode == 2 and rig.ecu.tester_freshness == 2


@rule("secoc_freshness")
def test_replayed_and_stale_commands_are_refused() -> None:
    rig = warmed_up()
    passive = rig.tester(cc.Mode.PASSIVE)
    rig.feed(passive, 0)
    rig.k += 20
    rig.feed(rig.tester(cc.Mode.FRAC_FUZZY), 0)
    rig.k += 20
    rig.feed(passive, 0)  # recorded 20 ms ago: stale now
    fuzzy_again = rig.tester(cc.Mode.FRAC_FUZZY, freshness=2)
    rig.k += 20
    rig.feed(fuzzy_again, 0)  # the same freshness as the last accepted: a replay
    assert rig.ecu.mode == 2 and rig.counter("tester_stale") == 1 and rig.counter("tester_replay") == 1


@rule("secoc_window")
def test_a_freshness_at_the_window_is_accepted() -> None:
    rig = warmed_up()
    rig.feed(rig.tester(cc.Mode.PASSIVE, freshness=LIMITS["FRAC_APP_TESTER_WINDOW"]))
    assert rig.ecu.mode == 0


@rule("secoc_window")
def test_a_freshness_beyond_the_window_is_refused() -> None:
    rig = warmed_up()
    rig.feed(rig.tester(cc.Mode.PASSIVE, freshness=LIMITS["FRAC_APP_TESTER_WINDOW"] + 1))
    assert rig.ecu.mode == 2 and rig.counter("tester_out_of_window") == 1


@rule("tester_gap")
def test_commands_at_the_minimum_gap_are_both_verified() -> None:
    rig = warmed_up()
    rig.feed(rig.tester(cc.Mode.PASSIVE), 0)
    rig.feed(rig.tester(cc.Mode.FRAC_FUZZY), TESTER_GAP_US)
    assert rig.counter("tester_commands") == 2


@rule("tester_gap")
def test_100_commands_1_us_apart_give_one_verification() -> None:
    rig = warmed_up()
    for n in range(100):
        rig.feed(rig.tester(cc.Mode.PASSIVE if n % 2 else cc.Mode.FRAC_FUZZY), n)
    assert rig.counter("tester_commands") == 1 and rig.counter("too_fast") == 99, "all 100 were applied before"


@rule("lockout")
def test_seven_bad_macs_do_not_lock_the_command_out() -> None:
    rig = warmed_up()
    for n in range(LIMITS["FRAC_APP_TESTER_LOCKOUT_FAILURES"] - 1):
        rig.feed(rig.tester(cc.Mode.PASSIVE, key=bytes(16)), n * TESTER_GAP_US)
    rig.feed(rig.tester(cc.Mode.PASSIVE), 7 * TESTER_GAP_US)
    assert rig.ecu.mode == 0 and rig.counter("tester_lockouts") == 0


@rule("lockout")
def test_eight_bad_macs_lock_the_command_out_for_one_second() -> None:
    rig = warmed_up()
    n = LIMITS["FRAC_APP_TESTER_LOCKOUT_FAILURES"]
    for i in range(n):
        rig.feed(rig.tester(cc.Mode.PASSIVE, key=bytes(16)), i * TESTER_GAP_US)
    good = rig.tester(cc.Mode.PASSIVE)
    rig.feed(good, n * TESTER_GAP_US)
    rig.feed(good, (n - 1) * TESTER_GAP_US + LIMITS["FRAC_APP_TESTER_LOCKOUT_US"] - 1)
    assert rig.ecu.mode == 2 and rig.counter("tester_locked_out") == 2, "refused for the whole second"
    rig.feed(good, (n - 1) * TESTER_GAP_US + LIMITS["FRAC_APP_TESTER_LOCKOUT_US"] + TESTER_GAP_US)
    assert rig.ecu.mode == 0, "accepted once the lockout is over"


@rule("tester_reserved")
def test_a_command_with_a_reserved_bit_is_refused_even_authentic() -> None:
    rig = warmed_up()
    msg = rig.tester(cc.Mode.PASSIVE)
    data = bytearray(msg.data)
    data[2] |= 0x01  # byte 2 is reserved; the MAC over it is then wrong too, the reserved check comes first
    rig.feed(reseal(msg, data))
    assert rig.ecu.mode == 2 and rig.counter("reserved_bits") == 1 and rig.counter("tester_bad_mac") == 0


# ---------------------------------------------------------------------------- the keys of both sides


def test_the_python_development_key_is_the_c_slot() -> None:
    """frac.secoc.DEVELOPMENT_KEY (the tester's) = firmware/keys/frac_secoc_dev_key.c (the ECU's, in the SIL lib)."""
    import ctypes

    from frac.sil.library import load_library

    class Slot(ctypes.Structure):
        _fields_ = [("magic", ctypes.c_uint32), ("key_id", ctypes.c_uint16), ("flags", ctypes.c_uint8),
                    ("reserved", ctypes.c_uint8), ("key", ctypes.c_uint8 * 16),
                    ("kcv", ctypes.c_uint8 * 4)]  # fmt: skip

    slot = Slot.in_dll(load_library().cdll, "frac_secoc_dev_key")
    assert bytes(slot.key) == DEVELOPMENT_KEY and slot.flags == 1
    from cryptography.hazmat.primitives.ciphers import algorithms
    from cryptography.hazmat.primitives.cmac import CMAC

    c = CMAC(algorithms.AES(DEVELOPMENT_KEY))
    c.update(b"")
    assert c.finalize()[:4] == bytes(slot.kcv)
    st_ = warmed_up().run_to_status(REST)
    assert st_.development_key and not st_.key_missing


# ---------------------------------------------------------------------------- property: random frame sequences


frame_kinds = st.sampled_from(["good", "good", "good", "jump", "bad_crc", "burst", "tester", "forged", "own_id"])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(frame_kinds, st.integers(0, 3), st.integers(-32768, 32767), st.integers(-25000, 25000),
                          st.integers(-2000, 2000), st.booleans()), min_size=1, max_size=300))  # fmt: skip
def test_random_frame_sequences_never_exceed_4000_n_nor_the_slew_limit(
    events: list[tuple[str, int, int, int, int, bool]],
) -> None:
    """Whatever arrives, every ActuatorCmd is within +-4000 N, moves at most FRAC_OUTPUT_SLEW_N per step, and a
    corner the step did not control only moves towards 0 N, at most FRAC_OUTPUT_RAMP_N per step."""
    rig = EcuRig(params=stiff_rig().params)  # the stiff law: large forces, so that the limits are exercised
    last = [(0, 0, 0)] * 4
    prev = (0, 0, 0, 0)
    for kind, corner, d, r, v, tick in events:
        if kind == "good":  # a plausible next sample: small consistent steps from the corner's last one
            ld, lr, lv = last[corner]
            nr = max(-25000, min(25000, lr + r // 4))
            last[corner] = (max(-32000, min(32000, ld + (lr + nr) // 100)), nr, max(-25000, min(25000, lv + v // 4)))
            rig.sensor(corner, *last[corner])
        elif kind == "jump":
            rig.sensor(corner, d, r, v)
        elif kind == "bad_crc":
            rig.feed(sensor_frame(corner, rig.counters[corner], d, r, v, seal=False), 300)
        elif kind == "burst":
            for n in range(4):
                rig.sensor(corner, *last[corner], offset_us=600 + n)
        elif kind == "tester":
            rig.feed(rig.tester(cc.Mode(abs(d) % 3), reset=v > 0), 900)
        elif kind == "forged":
            rig.feed(rig.tester(cc.Mode.PASSIVE, key=bytes(16)), 900)
        else:
            rig.feed(message_from_wire(0x100, 0x03, bytes(8)), 950)
        if not tick:
            rig.k += 1  # time passes without a step (a late tick): the next frames come a period later
            continue
        forces = rig.tick()
        for j, state in enumerate(rig.ecu.corner_states()):
            assert -4000 <= forces[j] <= 4000
            assert abs(forces[j] - prev[j]) <= SLEW
            if state != "OK":
                assert abs(forces[j]) <= abs(prev[j]) and abs(forces[j] - prev[j]) <= RAMP
        prev = forces
